//! Crossing Traffic instances: a square grid of `size` columns and rows.
//!
//! Row 1 is the pavement the robot starts on (at the east end), rows 2 to
//! size - 1 are lanes whose cars enter at the east end, and the top row
//! holds the goal, straight across from the start.

use super::{generated_by, real, Bundled, GenError, Params, RddlInstance};

#[derive(Clone, Debug)]
pub struct Spec {
    pub size: usize,
    pub input_rate: f64,
}

impl Spec {
    pub fn from_params(p: &Params) -> Result<Spec, GenError> {
        p.no_variant("crossing-traffic")?;
        Ok(Spec {
            size: p.size_in("crossing-traffic", "cells a side", 3..=30)?,
            input_rate: 0.3,
        })
    }
}

fn x(i: usize) -> String {
    format!("x{i}")
}

fn y(i: usize) -> String {
    format!("y{i}")
}

pub fn rddl(spec: &Spec) -> String {
    let n = spec.size;
    let mut nf = Vec::new();
    if spec.input_rate != 0.3 {
        nf.push(format!("INPUT-RATE = {}", real(spec.input_rate)));
    }
    for i in 1..n {
        nf.push(format!("NORTH({}, {})", y(i), y(i + 1)));
        nf.push(format!("SOUTH({}, {})", y(i + 1), y(i)));
        nf.push(format!("EAST({}, {})", x(i), x(i + 1)));
        nf.push(format!("WEST({}, {})", x(i + 1), x(i)));
    }
    for lane in 2..n {
        nf.push(format!("INPUT({}, {})", x(n), y(lane)));
    }
    nf.push(format!("GOAL({}, {})", x(n), y(n)));
    RddlInstance {
        comment: vec![
            generated_by(&format!("crossing-traffic --size {n} --to rddl")),
            String::new(),
            format!(
                "A {n} x {n} grid: {} lanes, cars entering at x{n} with probability {}; start (x{n}, y1), goal (x{n}, y{n}).",
                n - 2,
                real(spec.input_rate)
            ),
        ],
        domain: "crossing_traffic",
        name: format!("crossing_traffic_{n}"),
        objects: vec![
            ("xpos", (1..=n).map(x).collect()),
            ("ypos", (1..=n).map(y).collect()),
        ],
        non_fluents: nf,
        init: vec![format!("robot-at({}, {})", x(n), y(1))],
        max_nondef: Some(1),
        horizon: 40,
        discount: 1.0,
    }
    .text()
}

pub fn bundled(out: &mut Vec<Bundled>) {
    for n in [3, 4, 5, 6, 8, 10] {
        out.push(Bundled {
            path: format!("crossing-traffic/instance{n}.rddl"),
            text: rddl(&Spec {
                size: n,
                input_rate: 0.3,
            }),
        });
    }
}
