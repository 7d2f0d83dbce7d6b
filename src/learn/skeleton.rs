//! The skeleton: the RDDL domain a learned model is written into (its
//! types, fluents, reward and constraints; its cpfs are not read).

use crate::LearnError;
use relplan_front::diag::Diagnostics;
use relplan_front::source::FileId;
use relplan_front::syntax::ast::{Block, FluentKind, RddlFile};

/// One declared fluent of the skeleton.
#[derive(Clone, Debug)]
pub struct FluentDecl {
    pub name: String,
    pub params: Vec<String>,
    pub state: bool,
    pub action: bool,
    pub boolean: bool,
}

/// The domain a learned model is written into: its types, fluents, reward
/// and constraints (its cpfs are not read).
#[derive(Clone, Debug)]
pub struct Skeleton {
    pub file_name: String,
    pub text: String,
    pub ast: RddlFile,
    pub domain: String,
    pub fluents: Vec<FluentDecl>,
}

impl Skeleton {
    /// Reads a skeleton: an RDDL file with one domain, which must check
    /// clean (errors are rendered with file:line:col).
    pub fn parse(file_name: &str, text: &str) -> Result<Skeleton, LearnError> {
        let report = relplan_front::frontend::check_texts(
            &[(file_name, text)],
            &relplan_front::model::CheckOptions { warnings: false },
        );
        if report.diags.has_errors() {
            let mut msg = String::new();
            for d in report.diags.items.iter().filter(|d| d.is_error()) {
                msg.push_str(&relplan_front::diag::render(d, &report.sources, false));
                msg.push('\n');
            }
            msg.push_str("cannot use the skeleton: it has errors");
            return Err(LearnError::Skeleton(msg));
        }
        let mut diags = Diagnostics::new();
        let ast = relplan_front::syntax::parser::parse_file(FileId(0), text, &mut diags);
        let domains: Vec<_> = ast
            .blocks
            .iter()
            .filter_map(|b| match b {
                Block::Domain(d) => Some(d),
                _ => None,
            })
            .collect();
        let [d] = domains.as_slice() else {
            return Err(LearnError::Skeleton(format!(
                "{file_name}: a skeleton is one RDDL domain; this file has {}",
                domains.len()
            )));
        };
        let fluents = d
            .pvariables
            .iter()
            .map(|p| FluentDecl {
                name: p.name.name.clone(),
                params: p.params.iter().map(|t| t.name.clone()).collect(),
                state: p.kind == FluentKind::State,
                action: p.kind == FluentKind::Action,
                boolean: p.range.name == "bool",
            })
            .collect();
        Ok(Skeleton {
            file_name: file_name.to_string(),
            text: text.to_string(),
            domain: d.name.name.clone(),
            ast,
            fluents,
        })
    }

    /// Reads the skeleton from a file, or from the one domain among RDDL
    /// files and folders.
    pub fn from_paths(paths: &[std::path::PathBuf]) -> Result<Skeleton, LearnError> {
        for f in relplan_task::load::files(paths)? {
            if f.extension().is_some_and(|x| x == "rddl") {
                let text = std::fs::read_to_string(&f).map_err(|e| {
                    LearnError::Load(relplan_task::load::LoadError::Io(format!(
                        "{}: {e}",
                        f.display()
                    )))
                })?;
                if relplan_front::syntax::parser::split_blocks(&text)
                    .iter()
                    .any(|&(a, b)| text[a..b].trim_start().starts_with("domain"))
                {
                    return Skeleton::parse(&f.display().to_string(), &text);
                }
            }
        }
        Err(LearnError::Skeleton(
            "no RDDL domain among the files given as the skeleton".into(),
        ))
    }
}
