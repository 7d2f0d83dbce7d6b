//! Cleaning layouts: n dirty areas on a grid ceil(sqrt n) wide, near their
//! neighbours in the four directions. Each area's size is drawn uniformly;
//! an area is scattered with probability 1/5 and, if not, traversal with
//! probability 1/10. Every area starts dirty.

use super::{generated_by, Bundled, GenError, Lcg, Params, RddlInstance};
use std::fmt::Write;

#[derive(Clone, Debug)]
pub struct Spec {
    pub areas: usize,
    pub seed: u64,
}

impl Spec {
    pub fn from_params(p: &Params) -> Result<Spec, GenError> {
        p.no_variant("cleaning")?;
        Ok(Spec {
            areas: p.size_in("cleaning", "areas", 2..=40)?,
            seed: p.seed,
        })
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Size {
    Small,
    Medium,
    Big,
}

impl Size {
    pub fn name(self) -> &'static str {
        match self {
            Size::Small => "small",
            Size::Medium => "medium",
            Size::Big => "big",
        }
    }
}

#[derive(Clone, Debug)]
pub struct Area {
    pub size: Size,
    pub scattered: bool,
    pub traversal: bool,
}

/// The areas and the near pairs (both directions listed).
pub fn layout(spec: &Spec) -> (Vec<Area>, Vec<(usize, usize)>) {
    let mut rng = Lcg::new(spec.seed.wrapping_mul(7919).wrapping_add(spec.areas as u64));
    let areas: Vec<Area> = (0..spec.areas)
        .map(|_| {
            let size = [Size::Small, Size::Medium, Size::Big][rng.below(3)];
            let scattered = rng.chance(1, 5);
            let traversal = !scattered && rng.chance(1, 10);
            Area {
                size,
                scattered,
                traversal,
            }
        })
        .collect();
    let w = (spec.areas as f64).sqrt().ceil() as usize;
    let mut near = Vec::new();
    for a in 0..spec.areas {
        for b in 0..spec.areas {
            let (ra, ca) = (a / w, a % w);
            let (rb, cb) = (b / w, b % w);
            if ra.abs_diff(rb) + ca.abs_diff(cb) == 1 {
                near.push((a, b));
            }
        }
    }
    (areas, near)
}

fn area(i: usize) -> String {
    format!("area{}", i + 1)
}

pub fn horizon(spec: &Spec) -> u64 {
    3 * spec.areas as u64 + 10
}

pub fn rddl(spec: &Spec) -> String {
    let (areas, near) = layout(spec);
    let mut init = Vec::new();
    let mut summary = String::new();
    for (i, a) in areas.iter().enumerate() {
        init.push(format!("dirty({})", area(i)));
        init.push(format!("{}({})", a.size.name(), area(i)));
        let _ = write!(summary, " {}={}", area(i), a.size.name());
        if a.scattered {
            init.push(format!("scattered({})", area(i)));
            summary.push_str("+scattered");
        }
        if a.traversal {
            init.push(format!("traversal({})", area(i)));
            summary.push_str("+traversal");
        }
    }
    RddlInstance {
        comment: vec![
            generated_by(&format!(
                "cleaning --size {} --seed {} --to rddl",
                spec.areas, spec.seed
            )),
            String::new(),
            format!("{} dirty areas:{summary}.", spec.areas),
        ],
        domain: "cleaning",
        name: format!("cleaning_{}", spec.areas),
        objects: vec![("area", (0..spec.areas).map(area).collect())],
        non_fluents: near
            .iter()
            .map(|&(a, b)| format!("near({}, {})", area(a), area(b)))
            .collect(),
        init,
        max_nondef: Some(1),
        horizon: horizon(spec),
        discount: 1.0,
    }
    .text()
}

pub fn bundled(out: &mut Vec<Bundled>) {
    for n in [2, 4, 6, 10, 20, 40] {
        out.push(Bundled {
            path: format!("cleaning/instance{n}.rddl"),
            text: rddl(&Spec { areas: n, seed: 1 }),
        });
    }
}
