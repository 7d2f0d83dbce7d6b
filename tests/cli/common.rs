//! Helpers shared by this binary's tests: the workspace's own
//! (`relplan-test-support`) and those only these tests need.

pub use relplan_test_support::*;

/// Runs `relplan` with `args` from the top of the repository.
pub fn relplan(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_relplan"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap()
}

/// Runs `rddl-check` with `args` from the top of the repository.
pub fn rddl_check(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_rddl-check"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap()
}

/// The commands `relplan --help` lists (without `help`).
pub fn commands() -> Vec<String> {
    let help = relplan(&["--help"]);
    String::from_utf8_lossy(&help.stdout)
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|c| c != "help")
        .collect()
}
