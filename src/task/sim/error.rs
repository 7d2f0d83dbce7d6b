//! What stops a step: a distribution's bad parameter, a violated
//! constraint.

#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// A distribution got parameters outside its domain.
    BadParameter {
        distribution: &'static str,
        detail: String,
    },
    /// A constraint does not hold.
    Violation(Violation),
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::BadParameter {
                distribution,
                detail,
            } => {
                write!(f, "{distribution}: {detail}")
            }
            SimError::Violation(v) => write!(f, "{v}"),
        }
    }
}

impl std::error::Error for SimError {}

/// Which constraint failed.
#[derive(Clone, Debug, PartialEq)]
pub enum Violation {
    /// More actions set than max-nondef-actions allows.
    TooManyActions { set: usize, max: u32 },
    Constraint {
        kind: crate::ground::ConstraintKind,
        text: String,
    },
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Violation::TooManyActions { set, max } => {
                write!(f, "{set} actions set, but max-nondef-actions is {max}")
            }
            Violation::Constraint { kind, text } => {
                let k = match kind {
                    crate::ground::ConstraintKind::ActionPrecondition => "action precondition",
                    crate::ground::ConstraintKind::StateActionConstraint => {
                        "state-action constraint"
                    }
                    crate::ground::ConstraintKind::StateInvariant => "state invariant",
                };
                write!(f, "{k} violated: {text}")
            }
        }
    }
}
