//! A learned model as text in the format its file asks for, read back
//! before it is returned: Pasula's rules as libPRADA's rules, as PPDDL or
//! as RDDL on a skeleton.

use crate::skeleton::Skeleton;
use relplan_front::ndr::RuleFile;
use std::path::Path;

/// The formats NDR rules are written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RulesFormat {
    /// libPRADA's rule format (`.rules`, and any other extension).
    Rules,
    /// A PPDDL domain (`.pddl`, `.ppddl`).
    Ppddl,
    /// An RDDL domain on a skeleton (`.rddl`).
    Rddl,
}

impl RulesFormat {
    /// The format a file's extension asks for.
    pub fn of(path: &Path) -> RulesFormat {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "pddl" | "ppddl" => RulesFormat::Ppddl,
            "rddl" => RulesFormat::Rddl,
            _ => RulesFormat::Rules,
        }
    }
}

/// Why rules could not be written.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WriteError {
    /// RDDL needs the domain to write the rules into.
    #[error("writing the rules as RDDL needs the domain to write them into")]
    NoSkeleton,
    /// The rules say something the format cannot (a PPDDL limit, an action
    /// the skeleton does not have).
    #[error("cannot write the rules as {format}: {reason}")]
    Unwritable {
        format: &'static str,
        reason: String,
    },
    /// What was written does not read back as it was learned: a bug.
    #[error("the learned rules {0}")]
    ReadBack(String),
}

/// `rules` as text in `format`; `name` names the PPDDL domain, `header`
/// opens the RDDL file as comments.
pub fn rules_text(
    rules: &RuleFile,
    format: RulesFormat,
    name: &str,
    skeleton: Option<&Skeleton>,
    header: &str,
) -> Result<String, WriteError> {
    let text = relplan_front::ndr::print(rules);
    // What is written must read back as it was learned.
    let mut diags = relplan_front::diag::Diagnostics::new();
    let back = relplan_front::ndr::parse_file(relplan_front::source::FileId(0), &text, &mut diags);
    relplan_front::ndr::check::check(&back, &mut diags);
    if diags.has_errors() || relplan_front::ndr::shape(&back) != relplan_front::ndr::shape(rules) {
        return Err(WriteError::ReadBack("do not read back as written".into()));
    }
    match format {
        RulesFormat::Rules => Ok(text),
        RulesFormat::Ppddl => {
            let pddl = relplan_front::ndr::to_ppddl::to_ppddl(rules, name).map_err(|e| {
                WriteError::Unwritable {
                    format: "PPDDL",
                    reason: e.to_string(),
                }
            })?;
            let report = relplan_front::frontend::check_texts(
                &[("learned.pddl", &pddl)],
                &relplan_front::model::CheckOptions { warnings: false },
            );
            if report.diags.has_errors() {
                return Err(WriteError::ReadBack("as PPDDL do not check".into()));
            }
            Ok(pddl)
        }
        RulesFormat::Rddl => {
            let skel = skeleton.ok_or(WriteError::NoSkeleton)?;
            crate::rules_rddl::rules_to_rddl(skel, rules, header).map_err(|e| {
                WriteError::Unwritable {
                    format: "RDDL",
                    reason: e.to_string(),
                }
            })
        }
    }
}
