//! `relplan convert`: PPDDL problems to RDDL, an RDDL instance to PPDDL,
//! NDR rules to a PPDDL domain.

use crate::error::CliResult;
use crate::output::write_output;
use anyhow::Context;
use relplan_front::Language;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct ConvertArgs {
    /// Input files or directories.
    #[arg(required = true, value_name = "FILES")]
    pub files: Vec<PathBuf>,
    /// The problem or instance to convert (default: every PPDDL problem; for
    /// --to ppddl, the only RDDL instance).
    #[arg(long)]
    pub instance: Option<String>,
    /// The language to write.
    #[arg(long, value_enum)]
    pub to: Language,
    /// Write the files into this directory (created if needed).
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Horizon of translated PPDDL problems (PPDDL has none; mdpsim's turn limit).
    #[arg(long, default_value_t = 100)]
    pub horizon: u64,
}

pub fn run(args: ConvertArgs) -> CliResult {
    let opts = relplan_front::ppddl::to_rddl::Options {
        horizon: args.horizon,
        ..Default::default()
    };
    let files = relplan_task::load::convert(&args.files, args.to, args.instance.as_deref(), &opts)?;
    match &args.output {
        Some(dir) => {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            for (name, text) in &files {
                write_output(Some(&dir.join(name)), text)?;
            }
            eprintln!(
                "wrote {} file{} to {}",
                files.len(),
                if files.len() == 1 { "" } else { "s" },
                dir.display()
            );
        }
        None => {
            let mut all = String::new();
            for (name, text) in &files {
                // Each file's name in a comment of its own language: `;`
                // starts a PPDDL comment, `//` an RDDL one.
                let ppddl = name.ends_with(".ppddl") || name.ends_with(".pddl");
                let mark = if ppddl { ";;" } else { "//" };
                all.push_str(&format!("{mark} ---- {name}\n{text}\n"));
            }
            write_output(None, &all)?;
        }
    }
    Ok(0)
}
