//! Named choices: the planners, learners, algorithms and formats a user
//! picks by name on the command line or from Python. [`choices!`](crate::choices) declares
//! one as an enum from a single table (variant, name, aliases, help), and
//! derives from it the names, `Display`, `FromStr` and, in a crate built
//! with its `clap` feature, `clap::ValueEnum`, so that the command line's
//! names, its `--help` and the library's parser cannot drift apart.
//!
//! Written by hand rather than with strum and clap's derive: both would
//! need the names spelled twice, once per derive.

/// A name that is not one of a choice's names.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {kind} `{given}` (expected: {expected})")]
pub struct UnknownChoice {
    /// What was being chosen (`planner`, `learner`, ...).
    pub kind: &'static str,
    pub given: String,
    /// The names, as `a, b or c`.
    pub expected: String,
}

/// `a`, `a or b`, `a, b or c`.
pub fn or_list(names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [one] => (*one).to_string(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// Declares a named choice:
///
/// ```text
/// choices! {
///     /// The policy of `relplan simulate`.
///     pub enum PolicyKind: "policy" {
///         /// Every action at its default.
///         Noop = "noop",
///         /// rddlsim's RandomBoolPolicy.
///         Random = "random" | "random-bool",
///     }
/// }
/// ```
///
/// The enum derives `Clone, Copy, Debug, PartialEq, Eq, Hash`, and
/// serializes as its printed name (JSON written by a command reads as the
/// command line spells it); further
/// attributes before `pub enum` are kept. The first name is the one
/// printed; the others are accepted too. The string after the colon says
/// what is chosen, in error messages.
#[macro_export]
macro_rules! choices {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident : $kind:literal {
            $(
                $(#[doc = $doc:literal])*
                $variant:ident = $first:literal $(| $alias:literal)*
            ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        $vis enum $name {
            $( $(#[doc = $doc])* $variant ),+
        }

        impl $name {
            /// Every variant, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];
            /// Every variant's printed name, in declaration order.
            pub const NAMES: &'static [&'static str] = &[$($first),+];

            /// The printed name.
            pub fn name(self) -> &'static str {
                match self {
                    $($name::$variant => $first),+
                }
            }
        }

        impl ::std::fmt::Display for $name {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl ::std::str::FromStr for $name {
            type Err = $crate::choice::UnknownChoice;
            fn from_str(s: &str) -> ::std::result::Result<Self, Self::Err> {
                match s {
                    $($first $(| $alias)* => Ok($name::$variant),)+
                    _ => Err($crate::choice::UnknownChoice {
                        kind: $kind,
                        given: s.to_string(),
                        expected: $crate::choice::or_list(Self::NAMES),
                    }),
                }
            }
        }

        /// Serialized as its printed name, as the command line spells it.
        impl $crate::serde::Serialize for $name {
            fn serialize<S: $crate::serde::Serializer>(&self, s: S) -> ::std::result::Result<S::Ok, S::Error> {
                s.serialize_str(self.name())
            }
        }

        #[cfg(feature = "clap")]
        impl ::clap::ValueEnum for $name {
            fn value_variants<'a>() -> &'a [Self] {
                Self::ALL
            }
            fn to_possible_value(&self) -> ::std::option::Option<::clap::builder::PossibleValue> {
                Some(match self {
                    $($name::$variant => ::clap::builder::PossibleValue::new($first)
                        $(.alias($alias))*
                        .help(concat!($($doc),*).trim())),+
                })
            }
        }
    };
}
