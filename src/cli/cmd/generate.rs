//! `relplan generate`: instances of the bundled domains, of any size.

use crate::error::{CliError, CliResult};
use crate::output::write_output;
use anyhow::Context;
use relplan_domains as domains;
use relplan_front::Language;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct GenerateArgs {
    /// The domain (see --list).
    #[arg(required_unless_present_any = ["bundled", "list"])]
    pub domain: Option<String>,
    /// The instance's size (what it counts depends on the domain; see --list).
    #[arg(long, default_value_t = 3)]
    pub size: usize,
    /// Seed of domains whose layouts are random.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A variant of the domain (see --list).
    #[arg(long)]
    pub variant: Option<String>,
    /// The language to write.
    #[arg(long, value_enum, default_value_t = Language::Rddl)]
    pub to: Language,
    /// Write the PPDDL domain file of triangle-tireworld (its flat-tire
    /// probability depends on --variant) instead of a problem.
    #[arg(long)]
    pub domain_file: bool,
    /// Write to this file instead of standard output.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Rewrite every generated file below DIR (the bundled domains/ folder).
    #[arg(long, value_name = "DIR", conflicts_with = "domain")]
    pub bundled: Option<PathBuf>,
    /// List the domains, what --size means for each, and their variants.
    #[arg(long)]
    pub list: bool,
}

pub fn run(args: GenerateArgs) -> CliResult {
    if args.list {
        let mut out = String::new();
        for (d, size) in domains::GENERATORS {
            out.push_str(&format!("{d:<22} --size: {size}\n"));
        }
        let variants: Vec<String> = domains::VARIANTS
            .iter()
            .map(|(d, v)| format!("{d} {v}"))
            .collect();
        out.push_str(&format!("variants: {}\n", variants.join("; ")));
        write_output(None, &out)?;
        return Ok(0);
    }
    if let Some(dir) = &args.bundled {
        let files = domains::bundled();
        for f in &files {
            let path = dir.join(&f.path);
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent)
                    .with_context(|| format!("creating {}", parent.display()))?;
            }
            write_output(Some(&path), &f.text)?;
        }
        eprintln!("wrote {} files below {}", files.len(), dir.display());
        return Ok(0);
    }
    let domain = args.domain.as_deref().unwrap_or_default();
    let params = domains::Params {
        size: args.size,
        seed: args.seed,
        variant: args.variant.clone(),
    };
    let text = if args.domain_file {
        if domain != "triangle-tireworld" || args.to != Language::Ppddl {
            return Err(CliError::usage("--domain-file is for triangle-tireworld --to ppddl (the other domain files are written by hand, in domains/)"));
        }
        domains::tireworld::Spec::from_params(&params)
            .map(|s| domains::tireworld::ppddl_domain(&s))
            .map_err(CliError::usage)?
    } else {
        domains::generate(domain, args.to.name(), &params).map_err(CliError::usage)?
    };
    write_output(args.output.as_deref(), &text)?;
    Ok(0)
}
