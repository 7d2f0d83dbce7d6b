//! `relplan`: one command for the whole toolchain (see `relplan_cli`).

// Grounding builds and drops many small trees and strings; mimalloc makes
// that markedly cheaper than the system allocator.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    std::process::exit(relplan_cli::relplan_main());
}
