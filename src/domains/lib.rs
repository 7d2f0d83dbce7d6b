//! Instance generators for the bundled domains in `domains/`.
//!
//! The domain files there are written by hand; their instances come from
//! these generators, so that sizes can grow without hand-editing and the
//! bundled files stay reproducible: `relplan generate --bundled domains`
//! rewrites every one of them, and a test checks that the files on disk are
//! exactly what the generators produce. Each generator takes its size (and,
//! where a layout is random, a seed) and returns the text of an RDDL
//! instance (non-fluents block and instance block) or a PPDDL problem.
//!
//! Invariant: a generator is a pure function of its parameters. Random
//! layouts draw from [`Lcg`], whose sequence is fixed here, not from a crate
//! whose value stability may change between versions.

pub mod blocksworld;
pub mod cleaning;
pub mod cranfield;
pub mod crossing;
pub mod elevators;
pub mod table;
pub mod tireworld;

use std::fmt::Write;

/// One generated file of `domains/`: its path below `domains/` and its text.
#[derive(Clone, Debug)]
pub struct Bundled {
    pub path: String,
    pub text: String,
}

/// Every generated file of `domains/`, in a fixed order.
pub fn bundled() -> Vec<Bundled> {
    let mut out = Vec::new();
    tireworld::bundled(&mut out);
    blocksworld::bundled(&mut out);
    crossing::bundled(&mut out);
    elevators::bundled(&mut out);
    cranfield::bundled(&mut out);
    table::bundled(&mut out);
    cleaning::bundled(&mut out);
    out
}

/// The domains `relplan generate` knows, with what `--size` means for each.
pub const GENERATORS: &[(&str, &str)] = &[
    (
        "triangle-tireworld",
        "the triangle's size n (1-10 bundled): 2n+1 locations along a side",
    ),
    ("exploding-blocksworld", "the number of blocks"),
    (
        "crossing-traffic",
        "the grid's width and height (the road has size - 2 lanes)",
    ),
    (
        "elevators",
        "the number of floors (one elevator below 6, else two)",
    ),
    (
        "cranfield",
        "unused; without --variant the base assembly, with it det, noisy, exp4-peg, exp4-separator, exp5 or fasten",
    ),
    (
        "table-clearing",
        "the number of tableware objects (--variant ch4 or ch5)",
    ),
    ("cleaning", "the number of dirty areas (2-40)"),
];

/// The domains with variants (`relplan generate --variant`), and theirs.
pub const VARIANTS: &[(&str, &str)] = &[
    ("triangle-tireworld", "ippc|vmin"),
    ("cranfield", "det|noisy|exp4-peg|exp4-separator|exp5|fasten"),
    ("table-clearing", "ch4|ch5"),
];

/// Parameters shared by the generators (each reads what it needs).
#[derive(Clone, Debug)]
pub struct Params {
    pub size: usize,
    pub seed: u64,
    pub variant: Option<String>,
}

impl Params {
    /// The size, when it is in `range`; `what` says what it counts.
    pub fn size_in(
        &self,
        domain: &str,
        what: &str,
        range: std::ops::RangeInclusive<usize>,
    ) -> Result<usize, GenError> {
        if range.contains(&self.size) {
            Ok(self.size)
        } else {
            Err(GenError(format!(
                "{domain}: {} {what} is out of range; from {} to {}",
                self.size,
                range.start(),
                range.end()
            )))
        }
    }

    /// Refuses a variant for a domain that has none.
    pub fn no_variant(&self, domain: &str) -> Result<(), GenError> {
        match &self.variant {
            Some(v) => Err(GenError(format!("{domain} has no variants (got `{v}`)"))),
            None => Ok(()),
        }
    }
}

/// Why a generator refused its parameters.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct GenError(pub String);

/// Generates one instance of `domain` in `language` ("rddl" or "ppddl").
pub fn generate(domain: &str, language: &str, p: &Params) -> Result<String, GenError> {
    let no_ppddl = || {
        GenError(format!(
            "`{domain}` has no PPDDL encoding (triangle-tireworld and exploding-blocksworld have)"
        ))
    };
    match (domain, language) {
        ("triangle-tireworld", "rddl") => tireworld::rddl(&tireworld::Spec::from_params(p)?),
        ("triangle-tireworld", "ppddl") => tireworld::ppddl(&tireworld::Spec::from_params(p)?),
        ("exploding-blocksworld", "rddl") => {
            Ok(blocksworld::rddl(&blocksworld::Spec::from_params(p)?))
        }
        ("exploding-blocksworld", "ppddl") => {
            Ok(blocksworld::ppddl(&blocksworld::Spec::from_params(p)?))
        }
        ("crossing-traffic", "rddl") => Ok(crossing::rddl(&crossing::Spec::from_params(p)?)),
        ("elevators", "rddl") => Ok(elevators::rddl(&elevators::Spec::from_params(p)?)),
        ("cranfield", "rddl") => Ok(cranfield::rddl(cranfield::Variant::from_params(p)?)),
        ("table-clearing", "rddl") => Ok(table::rddl(&table::Spec::from_params(p)?)),
        ("cleaning", "rddl") => Ok(cleaning::rddl(&cleaning::Spec::from_params(p)?)),
        (_, "ppddl") if GENERATORS.iter().any(|(d, _)| *d == domain) => Err(no_ppddl()),
        _ => Err(GenError(format!(
            "no generator for `{domain}`; there are: {}",
            GENERATORS
                .iter()
                .map(|(d, _)| *d)
                .collect::<Vec<_>>()
                .join(", ")
        ))),
    }
}

/// A small linear congruential generator (Knuth's MMIX constants, high bits
/// out): the generators' only source of randomness, fixed so that a seed
/// names the same layout in every build.
#[derive(Clone, Debug)]
pub struct Lcg(u64);

impl Lcg {
    pub fn new(seed: u64) -> Lcg {
        let mut l = Lcg(seed ^ 0x9e37_79b9_7f4a_7c15);
        l.next();
        l
    }

    pub fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }

    /// Uniform in 0..n (n > 0; the bias is below 2^-31·n).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    /// True with probability num/den.
    pub fn chance(&mut self, num: u64, den: u64) -> bool {
        self.next() % den < num
    }

    /// Fisher-Yates shuffle.
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.below(i + 1);
            v.swap(i, j);
        }
    }
}

/// A real number as the RDDL and PPDDL printers write it: the shortest
/// decimal that reads back the same, with a decimal point.
pub fn real(x: f64) -> String {
    let s = format!("{x}");
    if s.contains('.') || s.contains('e') {
        s
    } else {
        format!("{s}.0")
    }
}

/// The text of an RDDL non-fluents block and instance block.
pub struct RddlInstance<'a> {
    /// Comment lines put above the blocks (without `//`).
    pub comment: Vec<String>,
    pub domain: &'a str,
    pub name: String,
    /// (type, objects), in order.
    pub objects: Vec<(&'a str, Vec<String>)>,
    /// Non-fluent assignments: `ROAD(a, b)` or `FLAT-PROB = 0.35`.
    pub non_fluents: Vec<String>,
    pub init: Vec<String>,
    /// `None` writes `pos-inf`.
    pub max_nondef: Option<u32>,
    pub horizon: u64,
    pub discount: f64,
}

impl RddlInstance<'_> {
    pub fn text(&self) -> String {
        let mut s = String::new();
        for c in &self.comment {
            if c.is_empty() {
                s.push_str("//\n");
            } else {
                let _ = writeln!(s, "// {c}");
            }
        }
        let _ = writeln!(s, "non-fluents nf_{} {{", self.name);
        let _ = writeln!(s, "    domain = {};", self.domain);
        s.push_str("    objects {\n");
        for (ty, objs) in &self.objects {
            let _ = writeln!(s, "        {ty} : {{{}}};", objs.join(", "));
        }
        s.push_str("    };\n");
        if !self.non_fluents.is_empty() {
            s.push_str("    non-fluents {\n");
            for nf in &self.non_fluents {
                let _ = writeln!(s, "        {nf};");
            }
            s.push_str("    };\n");
        }
        s.push_str("}\n\n");
        let _ = writeln!(s, "instance {} {{", self.name);
        let _ = writeln!(s, "    domain = {};", self.domain);
        let _ = writeln!(s, "    non-fluents = nf_{};", self.name);
        if !self.init.is_empty() {
            s.push_str("    init-state {\n");
            for i in &self.init {
                let _ = writeln!(s, "        {i};");
            }
            s.push_str("    };\n");
        }
        match self.max_nondef {
            Some(n) => {
                let _ = writeln!(s, "    max-nondef-actions = {n};");
            }
            None => s.push_str("    max-nondef-actions = pos-inf;\n"),
        }
        let _ = writeln!(s, "    horizon = {};", self.horizon);
        let _ = writeln!(s, "    discount = {};", real(self.discount));
        s.push_str("}\n");
        s
    }
}

/// The text of a PPDDL problem.
pub struct PpddlProblem<'a> {
    pub comment: Vec<String>,
    pub name: String,
    pub domain: String,
    /// (type, objects), in order.
    pub objects: Vec<(&'a str, Vec<String>)>,
    /// Initial atoms, without parentheses: `vehicle-at l-1-1`.
    pub init: Vec<String>,
    /// Goal atoms (a conjunction), without parentheses.
    pub goal: Vec<String>,
    pub goal_reward: f64,
}

impl PpddlProblem<'_> {
    pub fn text(&self) -> String {
        let mut s = String::new();
        for c in &self.comment {
            if c.is_empty() {
                s.push_str(";;\n");
            } else {
                let _ = writeln!(s, ";; {c}");
            }
        }
        let _ = writeln!(s, "(define (problem {})", self.name);
        let _ = writeln!(s, "  (:domain {})", self.domain);
        s.push_str("  (:objects");
        for (ty, objs) in &self.objects {
            s.push_str("\n   ");
            wrap_words(&mut s, objs.iter().map(String::as_str), 4);
            let _ = write!(s, " - {ty}");
        }
        s.push_str(")\n  (:init");
        for a in &self.init {
            let _ = write!(s, "\n   ({a})");
        }
        s.push_str(")\n  (:goal (and");
        for g in &self.goal {
            let _ = write!(s, "\n   ({g})");
        }
        s.push_str("))\n");
        let _ = writeln!(s, "  (:goal-reward {})", self.goal_reward);
        s.push_str("  (:metric maximize (reward)))\n");
        s
    }
}

/// Writes words separated by spaces, breaking lines before 78 columns with
/// `indent` spaces.
fn wrap_words<'a>(s: &mut String, words: impl Iterator<Item = &'a str>, indent: usize) {
    let mut col = indent;
    let mut first = true;
    for w in words {
        if !first {
            if col + 1 + w.len() > 78 {
                s.push('\n');
                s.push_str(&" ".repeat(indent));
                col = indent;
            } else {
                s.push(' ');
                col += 1;
            }
        }
        s.push_str(w);
        col += w.len();
        first = false;
    }
}

/// The line every generated file starts with.
pub fn generated_by(command: &str) -> String {
    format!("Generated by `relplan generate {command}`; do not edit by hand.")
}
