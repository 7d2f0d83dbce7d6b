//! `relplan completions` and `relplan man`: shell completions (clap_complete)
//! and man pages (clap_mangen) for both binaries, generated from the same
//! clap definitions as their `--help`, so they cannot drift from it.

use crate::error::CliResult;
use anyhow::Context;
use std::path::PathBuf;

/// Which program a completion script is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Program {
    Relplan,
    RddlCheck,
}

#[derive(clap::Args, Debug)]
pub struct CompletionsArgs {
    /// The shell to complete in.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
    /// The program to complete.
    #[arg(long = "for", value_enum, default_value_t = Program::Relplan)]
    pub program: Program,
}

#[derive(clap::Args, Debug)]
pub struct ManArgs {
    /// Write the pages into this directory (created if needed): relplan.1,
    /// relplan-<command>.1 for each command, rddl-check.1. Without it,
    /// relplan.1 goes to standard output.
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
}

fn command(p: Program) -> clap::Command {
    use clap::CommandFactory;
    match p {
        Program::Relplan => super::Cli::command(),
        Program::RddlCheck => crate::RddlCheckCli::command(),
    }
}

pub fn completions(args: CompletionsArgs) -> CliResult {
    let mut cmd = command(args.program);
    let name = cmd.get_name().to_string();
    clap_complete::generate(args.shell, &mut cmd, name, &mut std::io::stdout());
    Ok(0)
}

pub fn man(args: ManArgs) -> CliResult {
    let Some(dir) = args.output else {
        clap_mangen::Man::new(command(Program::Relplan))
            .render(&mut std::io::stdout())
            .context("writing the man page")?;
        return Ok(0);
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut written = 0;
    for program in [Program::Relplan, Program::RddlCheck] {
        let mut cmd = command(program);
        cmd.build();
        // One page per command, named as `man relplan-plan` finds it.
        let mut pages = vec![cmd.clone()];
        if program == Program::Relplan {
            for sub in cmd.get_subcommands().filter(|s| s.get_name() != "help") {
                let name = format!("{}-{}", cmd.get_name(), sub.get_name());
                pages.push(sub.clone().name(name));
            }
        }
        for page in pages {
            let path = dir.join(format!("{}.1", page.get_name()));
            let mut bytes = Vec::new();
            clap_mangen::Man::new(page)
                .render(&mut bytes)
                .context("rendering a man page")?;
            let text = String::from_utf8(bytes).context("a man page that is not UTF-8")?;
            crate::output::write_file(&path, &text)?;
            written += 1;
        }
    }
    eprintln!("wrote {written} man pages to {}", dir.display());
    Ok(0)
}
