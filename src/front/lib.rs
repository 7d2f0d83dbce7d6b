//! relplan's front end: text to checked models, for RDDL, PPDDL and the
//! NDR rules of libPRADA.
//!
//! - [`source`] and [`diag`]: the files of a run, spans, and the one
//!   diagnostic type every stage reports with.
//! - [`syntax`] (RDDL text to a tree with spans, and back) and [`model`]
//!   (names resolved, types checked).
//! - [`ppddl`] and [`ndr`]: the same for PPDDL and for NDR rules, and
//!   PPDDL's translation to RDDL.
//! - [`frontend`]: the file-set driver: which files are read together,
//!   parsed and checked as one set.
//!
//! Invariant: nothing here knows about grounding, simulation or planning;
//! the front end never panics on input and reports every problem of a run.

pub mod choice;
/// For [`choices!`]'s `Serialize`, so that its users need no serde of their own.
pub use serde;
pub mod diag;
pub mod frontend;
pub mod model;
pub mod ndr;
mod pest_error;
pub mod ppddl;
pub mod source;
pub mod syntax;

choices! {
    /// A language relplan reads and writes.
    pub enum Language: "language" {
        /// RDDL (rddlsim's grammar).
        Rddl = "rddl",
        /// PPDDL 1.0, as the IPPC 2004-2008 used it.
        Ppddl = "ppddl",
    }
}
