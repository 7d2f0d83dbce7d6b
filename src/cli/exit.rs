//! Exit codes, in blocks (`docs/exit-codes.md`). They live here only: the
//! libraries return typed errors, and the command line maps them to codes.

/// Success; for checks: no errors (warnings allowed).
pub const OK: i32 = 0;
/// Checks: warnings and `--deny-warnings`; `fmt --check`: not canonical.
pub const WARNINGS: i32 = 1;
/// The input has errors; they were all reported.
pub const ERRORS: i32 = 2;
/// Usage or I/O error.
pub const USAGE: i32 = 3;
/// A run stopped in the simulator itself.
pub const SIM: i32 = 10;
/// The planner cannot run on this task.
pub const PLANNER: i32 = 11;
/// The session could not be played.
pub const SESSION: i32 = 12;
/// Ctrl-C: the command stopped early, keeping what it had finished (128 +
/// SIGINT, as shells report it).
pub const INTERRUPTED: i32 = 130;
/// A bug: what relplan wrote does not read back as written.
pub const INTERNAL: i32 = 70;
