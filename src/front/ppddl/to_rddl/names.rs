//! RDDL names for PPDDL ones: RDDL's keywords and distribution names are
//! not free, and every fluent, type and action name is used once.

use std::collections::HashSet;

/// Words that cannot be RDDL fluent or type names (besides the
/// distributions' names, which [`reserved`] adds from their table).
const RESERVED: &[&str] = &[
    "if",
    "then",
    "else",
    "switch",
    "case",
    "default",
    "otherwise",
    "true",
    "false",
    "pos-inf",
    "neg-inf",
    "terminate-when",
    "forall",
    "exists",
    "sum",
    "prod",
    "min",
    "max",
    "argmin",
    "argmax",
    "object",
    "int",
    "real",
    "bool",
    "domain",
    "instance",
    "non-fluents",
    "types",
    "objects",
    "pvariables",
    "cpfs",
    "cdfs",
    "reward",
    "horizon",
    "discount",
    "level",
    "outcome",
    "goal-reached",
    "obj",
];

/// Whether a name is an RDDL keyword or a distribution's name.
fn reserved(name: &str) -> bool {
    RESERVED.contains(&name) || crate::syntax::ast::DistKind::from_name(name).is_some()
}

pub(super) struct Names {
    pub(super) used: HashSet<String>,
}

impl Names {
    pub(super) fn fresh(&mut self, want: &str) -> String {
        let mut n = want.to_string();
        let mut k = 1;
        while reserved(&n) || self.used.contains(&n) {
            k += 1;
            n = format!("{want}_{k}");
        }
        self.used.insert(n.clone());
        n
    }
}
