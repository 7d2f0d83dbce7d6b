//! Elevators instances: `size` floors, one elevator below six floors and two
//! from six on. Elevators start at the bottom floor, closed, heading up.
//! People going up arrive on the ground floor with probability 0.3 and on
//! the other floors below the top with 0.1; people going down arrive on the
//! floors above the ground floor with 0.15.

use super::{generated_by, real, Bundled, GenError, Params, RddlInstance};

#[derive(Clone, Debug)]
pub struct Spec {
    pub floors: usize,
    pub elevators: usize,
}

impl Spec {
    pub fn new(floors: usize) -> Spec {
        Spec {
            floors,
            elevators: if floors < 6 { 1 } else { 2 },
        }
    }

    pub fn from_params(p: &Params) -> Result<Spec, GenError> {
        p.no_variant("elevators")?;
        Ok(Spec::new(p.size_in("elevators", "floors", 2..=30)?))
    }
}

pub const ARRIVE_GROUND_UP: f64 = 0.3;
pub const ARRIVE_UP: f64 = 0.1;
pub const ARRIVE_DOWN: f64 = 0.15;

fn floor(i: usize) -> String {
    format!("f{i}")
}

fn elevator(i: usize) -> String {
    format!("e{i}")
}

pub fn rddl(spec: &Spec) -> String {
    let n = spec.floors;
    let mut nf = Vec::new();
    for i in 0..n {
        if i + 1 < n {
            let up = if i == 0 { ARRIVE_GROUND_UP } else { ARRIVE_UP };
            nf.push(format!("ARRIVE-UP({}) = {}", floor(i), real(up)));
        }
        if i > 0 {
            nf.push(format!("ARRIVE-DOWN({}) = {}", floor(i), real(ARRIVE_DOWN)));
        }
    }
    nf.push(format!("BOTTOM-FLOOR({})", floor(0)));
    nf.push(format!("TOP-FLOOR({})", floor(n - 1)));
    for i in 0..n - 1 {
        nf.push(format!("ADJACENT-UP({}, {})", floor(i), floor(i + 1)));
    }
    RddlInstance {
        comment: vec![
            generated_by(&format!("elevators --size {n} --to rddl")),
            String::new(),
            format!(
                "{n} floors, {} elevator(s), starting at the bottom floor.",
                spec.elevators
            ),
        ],
        domain: "elevators",
        name: format!("elevators_{n}"),
        objects: vec![
            ("elevator", (0..spec.elevators).map(elevator).collect()),
            ("floor", (0..n).map(floor).collect()),
        ],
        non_fluents: nf,
        init: (0..spec.elevators)
            .map(|e| format!("elevator-at-floor({}, {})", elevator(e), floor(0)))
            .collect(),
        max_nondef: Some(spec.elevators as u32),
        horizon: 40,
        discount: 1.0,
    }
    .text()
}

pub fn bundled(out: &mut Vec<Bundled>) {
    for n in [3, 4, 5, 6, 8, 10] {
        out.push(Bundled {
            path: format!("elevators/instance{n}.rddl"),
            text: rddl(&Spec::new(n)),
        });
    }
}
