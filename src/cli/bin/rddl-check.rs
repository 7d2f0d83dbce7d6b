//! `rddl-check`: the RDDL and PPDDL linter, the same as `relplan check`.

// Parsing and checking build and drop many small trees and strings;
// mimalloc makes that cheaper than the system allocator.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    std::process::exit(relplan_cli::rddl_check_main());
}
